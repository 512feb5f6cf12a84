"""The report: out/<name>/report.html, one self-contained page of figures and tables
drawn from a build folder's documents (and verify.json once `fieldc verify` ran)."""

from fieldc.report.render import render_report, render_report_from_docs

__all__ = ["render_report", "render_report_from_docs"]
