"""--help texts of the scene and tool scripts: each default stated once, the description's
layout kept. Standard library only (a --help must not wait for Taichi)."""
import argparse


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the description's layout and adds '(default: X)' once, only to options that take
    a value, have a default and do not state it in their help already."""

    def _get_help_string(self, action):
        text = action.help or ""
        if (action.option_strings and action.nargs != 0 and "default" not in text
                and action.default not in (None, argparse.SUPPRESS)):
            default = action.default
            if isinstance(default, (list, tuple)):
                default = " ".join(str(d) for d in default)
            text += f" (default: {default})".replace("%", "%%")
        return text


def module_help(doc, used_by, argv=None):
    """The command line of a module that has none of its own: --help says what it is and who
    uses it; anything else is refused."""
    p = argparse.ArgumentParser(description=doc.strip(), formatter_class=HelpFormatter,
                                epilog=f"This module has no command line of its own: {used_by}.")
    p.parse_args(argv)
