pnmpc_add_example(pnmpc-model-demo SOURCES model_demo.cpp)
