target_sources(pfem PRIVATE triangle_kernel.cpp fbar.cpp)
