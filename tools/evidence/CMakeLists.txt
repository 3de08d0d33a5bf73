# Evidence tools: programs run by hand that measure a region against ground truth and write the
# figures and tables in docs/ (one cogmap-evidence-<region> per region). They sit after all
# libraries because several need more than one region (calib: localview, hd, grid; dg --grid
# real: grid); the hooks they need beyond a library's contract come from its *_internal target.
cogmap_library(NAME cogmap_evidence SOURCES common/src/evidence.cpp DEPS cogmap_io)
target_include_directories(cogmap_evidence PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common/include)

set(COGMAP_EVIDENCE_DEPS cogmap_evidence cogmap_oracle cogmap_plot cogmap_io cogmap_config
  CLI11::CLI11 opencv_core opencv_imgproc opencv_imgcodecs)
cogmap_executable(NAME cogmap-evidence-hd SOURCES hd_main.cpp
  DEPS cogmap_hd_internal ${COGMAP_EVIDENCE_DEPS})
cogmap_executable(NAME cogmap-evidence-grid SOURCES grid_main.cpp
  DEPS cogmap_grid ${COGMAP_EVIDENCE_DEPS})
# --grid ideal (idealised sheets) or real (the libs/grid modules under oracle odometry).
cogmap_executable(NAME cogmap-evidence-dg SOURCES dg_main.cpp
  DEPS cogmap_dg cogmap_grid ${COGMAP_EVIDENCE_DEPS})
cogmap_executable(NAME cogmap-evidence-localview SOURCES localview_main.cpp
  DEPS cogmap_localview_internal ${COGMAP_EVIDENCE_DEPS})
cogmap_executable(NAME cogmap-evidence-calib SOURCES calib_main.cpp
  DEPS cogmap_localview cogmap_hd cogmap_grid ${COGMAP_EVIDENCE_DEPS})
cogmap_executable(NAME cogmap-evidence-bvc SOURCES bvc_main.cpp DEPS cogmap_bvc ${COGMAP_EVIDENCE_DEPS})
