"""The bodies of the ``hopper-bench`` commands, one module each (bench/cli.py declares
their flags and dispatches): each module's ``main(args)`` returns the exit code.
See CONTRIBUTING.md, Adding a command."""
