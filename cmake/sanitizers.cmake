# ASan + UBSan for the whole build (CI runs the unit tests this way).
if(UGV_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Under ASan, Eigen stops trusting malloc's 16-byte alignment and over-allocates to
  # align by hand, while prebuilt libraries built without ASan (pagmo's CMA-ES, Ceres)
  # use malloc as it is; as the copies of Eigen's inline templates are shared across
  # the link, memory allocated one way was freed the other (a heap-buffer-overflow in
  # pagmo::cmaes). ASan's malloc returns 16-byte aligned blocks on x86_64, like glibc's.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
