‰PNG

 binary junk