"""Subcommands of the ``tetherdyn`` command line.

Each module here defines ``register(subparsers)``, which adds one subcommand whose parser
sets ``func`` to a function taking the parsed arguments and returning an exit code.
"""
