"""Regenerate the README's parameter table from mission_manager/parameters/ (test_config
checks they agree): python scripts/readme_params.py"""

import re
from pathlib import Path

from mission_manager.core.planning.config import markdown_table

readme = Path(__file__).resolve().parent.parent / "README.md"
text = readme.read_text()
new = re.sub(
    r"(<!-- parameters: generated -->\n)(.*?)(\n<!-- /parameters -->)",
    lambda m: m.group(1) + markdown_table().strip() + m.group(3),
    text,
    flags=re.S,
)
readme.write_text(new)
print("README parameter table", "updated" if new != text else "already current")
