"""The notebooks' figure helpers, chapter by chapter (10-12, 13-15, 20-23). Drawing for the book
only; imported by the notebooks alone.
"""
