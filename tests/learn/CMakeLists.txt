pernav_add_test(learn_gradcheck_tests SOURCES gradcheck_test.cpp LIBS pernav::learn)
pernav_add_test(learn_td3_tests SOURCES td3_test.cpp LIBS pernav::learn)
