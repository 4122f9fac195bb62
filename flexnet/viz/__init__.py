"""Presentation: drawings of mechanisms, figures, text and HTML display, reports."""
