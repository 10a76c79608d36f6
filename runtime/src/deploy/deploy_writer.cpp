// filled by the deploy-format work
