"""``python -m kbtool``: the same command as ``kbtool``."""

from kbtool.cli.app import main

if __name__ == "__main__":
    main()
