"""Shared matplotlib helpers and the tours' plots (sequential, bundle, mission): they draw what the numeric
packages computed, and compute nothing themselves (no decomposition, solve or simulation). May import
model/ and simultaneous/ (the photos' rotation matrices); imported by tours, report/figures and book/,
never by a numeric package.
"""
