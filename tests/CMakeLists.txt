add_subdirectory(core)
add_subdirectory(datasets)
add_subdirectory(datagen)
