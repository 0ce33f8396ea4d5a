"""The report a researcher reproduces the thesis from: `dualhoist report` (document.py)."""
