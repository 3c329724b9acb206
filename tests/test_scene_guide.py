"""docs/writing_a_scene.md builds scenes/dam_break.py step by step: every Python block it shows is
a piece of the scene as it is, line for line, so that the guide cannot drift from the code."""
import os
import re

from conftest import ROOT

GUIDE = os.path.join(ROOT, "docs", "writing_a_scene.md")
SCENE = os.path.join(ROOT, "scenes", "dam_break.py")


def blocks():
    return re.findall(r"```python\n(.*?)```", open(GUIDE).read(), flags=re.S)


def test_the_guide_shows_the_scene():
    assert len(blocks()) >= 10


def test_every_block_is_the_scenes_code():
    scene = open(SCENE).read()
    for block in blocks():
        assert block in scene, f"docs/writing_a_scene.md shows code that scenes/dam_break.py does not hold:\n{block}"
