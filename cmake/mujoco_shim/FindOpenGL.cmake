# Stand-in for FindOpenGL during find_package(mujoco) only (cmake/GraspDependencies.cmake), used when
# the real OpenGL is absent (the aarch64 cross build): Debian's mujocoConfig.cmake asks for OpenGL for
# MuJoCo's own renderer, which libmujoco does not link and this project never calls.
set(OpenGL_FOUND TRUE)
set(OPENGL_FOUND TRUE)
