"""The command line: its arguments, its commands, learning runs, the demo and the reports."""
