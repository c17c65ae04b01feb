# (package under construction in this commit series)
