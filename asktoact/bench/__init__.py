"""Benchmarks behind `ask-to-act bench <target>`: each module measures and prints, never asserts."""
