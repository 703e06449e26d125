# plot module: figures on cairo (line plots, confusion matrices, points on images, FAP curves,
# side-by-side composition). Depends on core only.
ef_module(ef_plot SOURCES plot.c fapcurves.c LIBS ef_core PkgConfig::CAIRO m)
