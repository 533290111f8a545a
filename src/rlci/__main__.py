"""``python -m rlci``: the same as the ``rlci`` command."""

from rlci.cli import console_main

if __name__ == "__main__":
    console_main()
