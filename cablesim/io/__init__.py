"""Files: robot files, data files, output folders, the CASPR importer, exported C."""
