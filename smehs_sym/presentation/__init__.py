"""What people read: tables and figures made from the numbers of the layers below, the
sentences generated from them, and the document writer."""
