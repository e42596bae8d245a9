"""Rows of numbers written as text a block at a time, for the text formats (OBJ, LandXML): one
%-formatting over a block of rows, not a Python call per row, and never the whole file as one
string."""

# Rows formatted per block.
BLOCK_ROWS = 65536


def write_rows(file, row_format, rows):
    """Write each row of the 2-D array ``rows`` to the text ``file`` with ``row_format``, a
    %-format of one row's values (its line end included)."""
    for start in range(0, len(rows), BLOCK_ROWS):
        block = rows[start : start + BLOCK_ROWS]
        file.write((row_format * len(block)) % tuple(block.reshape(-1).tolist()))
