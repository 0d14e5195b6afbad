"""The ``swebench`` command. It only assembles the subcommands that the layers below
define; nothing below imports it."""
