"""``python -m topotrack``: the command line, as the installed ``topotrack`` command runs it."""

from .cli.main import main

if __name__ == "__main__":  # not when a tool imports the module (pytest's doctest collection)
    main()
