cogmap_library(NAME cogmap_plot SOURCES src/figure.cpp DEPS opencv_core opencv_imgproc opencv_imgcodecs)
cogmap_test(NAME plot_test SOURCES src/figure_test.cpp DEPS cogmap_plot)
