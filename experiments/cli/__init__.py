"""The ``fwmg`` command line: its subcommands, their shared arguments and checks."""
