"""The trial report: one self-contained HTML file (inline SVG charts, PNG data URIs, no network) from a run folder."""

from .html import render_report, write_report

__all__ = ["render_report", "write_report"]
