// the helper the breach includes
