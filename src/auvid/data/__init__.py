"""Dataset format, reading/writing, validation and import of test logs."""
