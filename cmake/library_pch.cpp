// Compiles the libraries' shared precompiled header (cmake/library_pch.hpp).
