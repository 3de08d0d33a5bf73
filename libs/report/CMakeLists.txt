cogmap_library(NAME cogmap_report SOURCES src/report.cpp src/bvc_report.cpp
  DEPS cogmap_eval cogmap_expmap cogmap_plot cogmap_io cogmap_config cogmap_bvc)
cogmap_executable(NAME cogmap-report SOURCES app/report_main.cpp DEPS cogmap_report CLI11::CLI11)
cogmap_test(NAME report_test SOURCES src/report_test.cpp DEPS cogmap_report)
cogmap_test(NAME bvc_report_test SOURCES src/bvc_report_test.cpp DEPS cogmap_report)
