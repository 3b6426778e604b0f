"""Reference answers the judges compare against; never imported by student code."""
