"""Studies of amsv-blocks: the paper's tables and figures, step checks."""
