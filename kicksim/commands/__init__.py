"""CLI subcommands: one module each with NAME, HELP, add_arguments(parser) and run(args) -> int.

Modules here are imported at CLI start-up, so they import heavy packages inside run() only.
"""
