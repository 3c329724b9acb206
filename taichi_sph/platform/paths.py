"""Where the scene scripts and the tools are: beside the package in a checkout (scenes/,
tools/), or installed with it as the packages taichi_sph_scenes and taichi_sph_tools
(pyproject.toml maps those folders), so that one command works from any folder."""
import importlib.util
import os

_CHECKOUT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _folder(name, package):
    here = os.path.join(_CHECKOUT, name)
    if os.path.isdir(here):
        return here
    spec = importlib.util.find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        raise FileNotFoundError(f"neither {here} nor an installed {package} holds the {name}")
    return list(spec.submodule_search_locations)[0]


def scenes_dir():
    """The folder of the scene scripts (<scene>.py)."""
    return _folder("scenes", "taichi_sph_scenes")


def tools_dir():
    """The folder of the tools (study.py, report.py, bench.py, ...)."""
    return _folder("tools", "taichi_sph_tools")


def scene_script(name):
    """The path of scenes/<name>.py."""
    return os.path.join(scenes_dir(), f"{name}.py")
