pernav_add_test(learn_gradcheck_tests SOURCES gradcheck_test.cpp LIBS pernav::learn)
