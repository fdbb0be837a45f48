<robot name='u'><link name='a'>
