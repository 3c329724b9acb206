#!/usr/bin/env python3
"""What every tool's --help shares (taichi_sph/run/helptext.py): the formatter that states each
default once, and the --help of the modules that have no command line of their own."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from taichi_sph.run.helptext import HelpFormatter, module_help  # noqa: E402,F401

if __name__ == "__main__":
    module_help(__doc__, "the tools import it")
