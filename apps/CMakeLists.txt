# Command-line programs.
