"""Build the study report (Markdown + HTML) from the artifacts the stages wrote."""
