"""The layer under everything: errors, argument checks, signals, safe file writes, figure saving,
the closing base of what holds resources. Imports nothing else of mjwalker."""
