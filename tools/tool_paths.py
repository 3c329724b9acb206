"""sys.path for the tools, wherever one lives in tools/: the checkout (its taichi_sph), the scenes
and every group (studies, figures, bench, testing), so that a tool imports another by its module
name. In an installed package the same folders are taichi_sph_tools/ and taichi_sph_scenes/."""
import importlib.util
import os
import sys

TOOLS = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(TOOLS)
GROUPS = ("studies", "figures", "bench", "testing")


def _scenes():
    here = os.path.join(ROOT, "scenes")
    if os.path.isdir(here):
        return here
    spec = importlib.util.find_spec("taichi_sph_scenes")
    return list(spec.submodule_search_locations)[0] if spec and spec.submodule_search_locations else here


SCENES = _scenes()
for _p in [SCENES, TOOLS, *(os.path.join(TOOLS, g) for g in GROUPS), ROOT]:
    if _p not in sys.path:
        sys.path.insert(0, _p)
