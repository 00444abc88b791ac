"""The studies: thin scripts that compute through amsv_blocks.analysis and amsv_blocks.systems and write their files."""
