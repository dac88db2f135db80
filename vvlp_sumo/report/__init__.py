"""Tables, figures and text summaries (the only package that imports matplotlib)."""
