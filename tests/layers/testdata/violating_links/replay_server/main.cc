// (a source for the target; never built)
int main() { return 0; }
