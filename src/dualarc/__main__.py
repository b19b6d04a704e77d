"""``python -m dualarc``: the ``dualarc`` command."""

from .cli import console_main

if __name__ == "__main__":
    console_main()
