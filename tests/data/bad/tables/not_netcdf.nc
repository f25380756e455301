This is a text file with a .nc name: not a netCDF table.
