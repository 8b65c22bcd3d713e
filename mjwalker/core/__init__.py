"""The layer under everything: errors, argument checks, signals, safe file writes, figure saving.
Imports nothing else of mjwalker."""
