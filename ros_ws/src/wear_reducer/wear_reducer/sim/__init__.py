"""(table of contents: filled below)"""
