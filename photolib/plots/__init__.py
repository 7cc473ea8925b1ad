"""Shared matplotlib helpers and the tours' plots (sequential, bundle, mission). Imported by tours,
report/figures and book/; never by a numeric package.
"""
