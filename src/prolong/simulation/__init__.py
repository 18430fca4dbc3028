"""simulation: see STYLE.md (filled by later issues)."""
