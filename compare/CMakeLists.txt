# compare/: metrics, reports and the smap command line (see CMakeLists.txt.planned).
