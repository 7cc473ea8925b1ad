"""Reports of one run: the text/Markdown document, the bundle and orientation reports and JSON
results, and the CLI's PNG figures (matplotlib only in figures.py). Imports the numeric packages
and plots/; never book/.
"""
