"""Writers: the analysis report (markdown/JSON), the figures (the only matplotlib user), CSV and
JSON tables, and the design's file set (``design_files``: STEP/STL/DXF from ``swgcad.cad``,
pictures from 2-D outlines, the tables).  Nothing here computes a verdict.

May import: every layer below it (analysis, optimize, check, meshing, geometry, base) and
``swgcad.cad`` lazily, inside the functions that export solids.
"""
