"""End-to-end jobs: each reads its inputs, runs the library and writes files."""
