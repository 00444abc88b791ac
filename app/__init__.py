"""The application on top of the library: the ``amsv`` command line, scenario files, results folders,
plots, animation and the docs' figures.

It imports ``amsv_blocks`` (the blocks, planning, avoidance, the simulator and metrics),
``amsv_blocks.systems`` (the loops and runs) and ``amsv_blocks.analysis``; none of those import it
(``docs/layout.md``).
"""
