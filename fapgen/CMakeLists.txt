# fapgen module: sources are added by the module's owner
