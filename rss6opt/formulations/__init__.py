"""Problem families, one module each; importing this package registers their variants."""
