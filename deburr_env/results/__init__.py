"""The results pages: Markdown tables of the stored rows, where each came from, and the command that
writes ``docs/results/`` from them (``deburr-figures pages``)."""
