"""The docs site's generated parts and the checks of its pages (not part of fieldc).

markers      expands `<!-- fieldc:NAME ARGS -->` markers in a page (docs/hooks.py calls it)
commands     each registered click command's usage and options, as markdown
catalog      the scanner catalog (fieldc.catalog.MODELS) as a table, one row per field
machine_ref  the machine-file reference table, from the loader's own definitions
markdown     what the tests read from a page: fenced blocks, inline code, links, headings
cmdline      parses a `fieldc ...` command line with the click command's own parser
figures      the docs' figures, drawn by fieldc.report's own figure code
"""
