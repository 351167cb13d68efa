# Validation tests: pfem_validation_test(<case> <case>.cpp)
