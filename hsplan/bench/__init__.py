"""Batch comparisons: bench files, runs that survive crashes, executors and reports."""
