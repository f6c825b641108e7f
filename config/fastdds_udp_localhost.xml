<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile of every process mission_manager's demo and tests start
  (FASTRTPS_DEFAULT_PROFILES_FILE, set by mission_manager/demo/processes.py::environment).

  ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST makes rmw_fastrtps (Jazzy) replace Fast DDS's builtin
  transports by a shared-memory and a UDP one, so FASTDDS_BUILTIN_TRANSPORTS does not reach them.
  A kill -9 leaves the shared-memory ports behind, and a participant restarted onto its
  predecessor's port may never hear the others (eProsima/Fast-DDS#5053, #4728): the fault tests
  and the demo's faults kill processes on purpose. With user data announced on UDP over loopback
  only, no shared-memory port is opened. Discovery stays rmw_fastrtps's (localhost peers).

  On one host an operator who restarts nodes with kill -9 may use it too; on a fleet network
  (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET) it would keep the data on this host: leave it out there.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="mission_manager_udp_localhost" is_default_profile="true">
    <rtps>
      <defaultUnicastLocatorList>
        <locator>
          <udpv4>
            <address>127.0.0.1</address>
          </udpv4>
        </locator>
      </defaultUnicastLocatorList>
    </rtps>
  </participant>
</profiles>
