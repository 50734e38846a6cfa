"""Tasks: end-to-end jobs that read inputs, run the library and write files."""
