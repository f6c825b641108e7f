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

  Discovery on one host: a node's process imports for about a second before its participant
  exists, so the processes of a graph (and a node restarted after a kill -9) come up seconds
  apart. Fast DDS's 5 initial announcements 100 ms apart are over before a later participant
  listens, and a participant that misses them is heard only at the next periodic announcement,
  3 s later by default: a pair of nodes matched 3-4 s late (a setpoint stream the supervisor did
  not hear for seconds after the start). Twenty initial announcements 200 ms apart cover a
  start spread over 4 s, and an announcement every second bounds a late match by about 1 s. On
  the loopback this traffic is a few packets per second per participant.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="mission_manager_udp_localhost" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseAnnouncement>
            <sec>1</sec>
          </leaseAnnouncement>
          <initialAnnouncements>
            <count>20</count>
            <period>
              <nanosec>200000000</nanosec>
            </period>
          </initialAnnouncements>
        </discovery_config>
      </builtin>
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
