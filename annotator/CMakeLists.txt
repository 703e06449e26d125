# annotator: sources added by its owner
