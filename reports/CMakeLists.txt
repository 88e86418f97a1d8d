cylpose_library(reports SOURCES scoring.cpp PUBLIC cylpose::core)
