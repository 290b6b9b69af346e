! The Fortran module's wrappers of osao_set_log_callback, osao_setting_* and osao_last_report:
! a run of one masked frame, its progress lines caught by a Fortran callback.
!   test_module OUTPUT_DIR      exits with status 1 after printing what was wrong
module log_lines
  use, intrinsic :: iso_c_binding, only: c_ptr
  use osao, only: osao_c_string
  implicit none
  integer :: count = 0                          ! lines received
  character(len=256) :: first = ''              ! the first of them
contains
  subroutine on_line(line, user_data) bind(c)
    type(c_ptr), value :: line, user_data
    count = count + 1
    if (count == 1) first = osao_c_string(line)
  end subroutine on_line
end module log_lines

program test_module
  use, intrinsic :: iso_c_binding
  use osao
  use osao_query
  use log_lines
  implicit none
  real(c_double), target :: x(3, 8)
  integer(c_int32_t), target :: types(8)
  integer(c_int8_t), target :: mask(8)
  type(osao_context) :: ctx
  type(osao_frame_report) :: report
  type(osao_box) :: box
  character(len=4096) :: arg
  character(len=:), allocatable :: dir
  integer :: i, k, failed, arglen
  character(len=4200) :: padded                 ! a file name in a fixed-length variable
  character(len=16) :: name                     ! a label value's name, likewise
  character(len=512) :: line
  logical :: found

  failed = 0
  call get_command_argument(1, arg, arglen)
  dir = trim(arg)
  do i = 1, 8
    x(:, i) = [real(mod(i - 1, 2), c_double), real(mod((i - 1)/2, 2), c_double), &
               real((i - 1)/4, c_double)] + 0.5d0
  end do
  types = 1
  mask = 1_c_int8_t
  mask(1:3) = 0_c_int8_t                        ! 5 of 8 are drawn
  box = osao_make_box([0d0, 0d0, 0d0], [2d0, 2d0, 2d0])

  if (osao_initialize(ctx, deck_text='every 1 size 32 32 log none queue 0'//new_line('a')// &
                      'output '//dir//'/ft.*.png'//new_line('a')) /= OSAO_OK) then
    print '(a)', 'osao_initialize: '//osao_last_error()
    stop 1
  end if
  if (osao_set_log_callback(ctx, on_line) /= OSAO_OK) call fail('osao_set_log_callback')
  if (osao_set_value(ctx, 'temp', 1.5d0) /= OSAO_OK) call fail('osao_set_value')
  if (osao_setting_output(ctx) /= dir//'/ft.*.png') &
    call fail('output is '//osao_setting_output(ctx))
  if (osao_setting_log(ctx) /= 'none') call fail('log is not none')
  if (osao_setting_every(ctx) /= 1_c_int64_t) call fail('every is not 1')
  if (osao_setting_type_radius(ctx, 1) /= 0d0) call fail('type 1 has a radius')
  if (osao_setting_highest_type(ctx) /= 0) call fail('a highest type is named')

  if (osao_execute(ctx, 0, 0d0, osao_particles_xyz(x, types, mask=mask), box) /= OSAO_OK) &
    call fail('osao_execute: '//osao_last_error(ctx))
  if (osao_last_report(ctx, report) /= OSAO_OK) call fail('osao_last_report')
  if (report%step /= 0 .or. report%dropped /= 0 .or. report%frames /= 1) call fail('the report')
  if (report%particles /= 5) call fail('the report does not count 5 drawn particles')
  if (osao_c_string(report%file) /= dir//'/ft.000000000.png') &
    call fail('the report names '//osao_c_string(report%file))
  if (count /= 1 .or. index(first, 'step 0: 5 particles') /= 1) &
    call fail('the progress line: '//trim(first))
  ! Bonds, 1-based (the wrapper hands osao 0-based pairs): checked and passed on.
  if (osao_execute(ctx, 1, 0d0, x, types=types, box=box, bonds=reshape([1, 2, 3, 4], [2, 2])) &
      /= OSAO_OK) call fail('osao_execute with bonds: '//osao_last_error(ctx))
  ! Opacity per particle: the first two not drawn, the others by type (opaque).
  if (osao_execute(ctx, 2, 0d0, x, types=types, box=box, &
                   opacity=[0.0_c_float, 0.0_c_float, (-1.0_c_float, k = 3, 8)]) /= OSAO_OK) &
    call fail('osao_execute with opacity: '//osao_last_error(ctx))
  if (osao_last_report(ctx, report) /= OSAO_OK) call fail('osao_last_report')
  if (report%particles /= 6) call fail('opacity 0 did not leave two particles out')
  ! Arrays of the wrong shape are bad arguments as osao's own: under the deck's `on_error warn`
  ! the frame is dropped, said, and the run goes on (OSAO_OK).
  if (osao_execute(ctx, 3, 0d0, x, types=types, box=box, opacity=[0.5_c_float]) /= OSAO_OK) &
    call fail('a refusal under on_error warn did not return OSAO_OK')
  if (osao_last_report(ctx, report) /= OSAO_OK) call fail('osao_last_report')
  if (report%step /= 3 .or. report%dropped == 0) &
    call fail('an opacity array shorter than the particles was taken')
  if (index(osao_last_error(ctx), 'opacity has 1 value') == 0) &
    call fail('the short opacity array is not what osao_last_error says: '//osao_last_error(ctx))
  ! bonds(nbonds, 2), the transpose of bonds(2, nbonds): refused, not read as other pairs.
  if (osao_execute(ctx, 4, 0d0, x, types=types, box=box, &
                   bonds=reshape([1, 2, 3, 4, 5, 6], [3, 2])) /= OSAO_OK) &
    call fail('bonds(3, 2) were read as pairs of particle indices')
  if (index(osao_last_error(ctx), 'bonds(2, nbonds)') == 0) &
    call fail('the bonds'' shape is not what osao_last_error says: '//osao_last_error(ctx))
  ! Fewer bond types than bonds: refused, not read past the array's end.
  if (osao_execute(ctx, 4, 0d0, x, types=types, box=box, bonds=reshape([1, 2, 3, 4], [2, 2]), &
                   bond_types=[1_c_int32_t]) /= OSAO_OK) &
    call fail('1 bond type for 2 bonds was taken')
  if (index(osao_last_error(ctx), 'bond_types has 1 value') == 0) &
    call fail('the short bond_types is not what osao_last_error says: '//osao_last_error(ctx))
  ! The next call that osao itself reads leaves the wrapper's message behind.
  if (osao_execute(ctx, 5, 0d0, x, types=types, box=box) /= OSAO_OK) &
    call fail('osao_execute after a refusal: '//osao_last_error(ctx))
  if (index(osao_last_error(ctx), 'bonds(2, nbonds)') /= 0) &
    call fail('a refusal''s message outlived the next call')
  ! x(3, n) that osao_particles_xyz cannot describe: said as such (they were said as NULL
  ! positions, 'x, y and z must not be NULL when count > 0').
  if (osao_execute(ctx, 6, 0d0, x(1:2, :), types=types, box=box) /= OSAO_OK) &
    call fail('x(2, 8) was not refused under on_error warn')
  if (index(osao_last_error(ctx), 'x is x(2, 8): it must be x(3, n)') == 0) &
    call fail('x(2, 8) is not what osao_last_error says: '//osao_last_error(ctx))
  if (osao_execute(ctx, 7, 0d0, x, types=types(1:4), box=box) /= OSAO_OK) &
    call fail('4 types for 8 particles were not refused under on_error warn')
  if (index(osao_last_error(ctx), 'types has 4 values for 8 particles') == 0) &
    call fail('the short types are not what osao_last_error says: '//osao_last_error(ctx))
  if (osao_execute(ctx, 8, 0d0, x(:, 8:1:-1), types=types, box=box) /= OSAO_OK) &
    call fail('a reversed x was not refused under on_error warn')
  if (index(osao_last_error(ctx), 'x is a reversed section') == 0) &
    call fail('the reversed x is not what osao_last_error says: '//osao_last_error(ctx))
  if (osao_flush(ctx) /= OSAO_OK) call fail('osao_flush')
  if (osao_finalize(ctx) /= OSAO_OK) call fail('osao_finalize')
  if (osao_set_value(ctx, 'temp', 1d0) /= OSAO_ERROR_ARGUMENT) &
    call fail('osao_set_value on a finalized context')
  if (count /= 5) call fail('no summary line at osao_finalize')  ! steps 0, 1, 2, 5 and it
  ! Names in fixed-length variables, padded with blanks as Fortran pads them: the deck file
  ! (it was "cannot read the deck 'DIR/fd.deck     '") and the label value's name (it was kept
  ! as 'temp     ', and the label showed '?').
  open (newunit=k, file=dir//'/fd.deck', status='replace', action='write')
  write (k, '(a)') 'every 1 size 32 32 queue 0 log '//dir//'/fd.log'
  write (k, '(a)') 'output '//dir//'/fd.*.png'
  write (k, '(a)') 'label "{v_temp}" fontsize 30'
  close (k)
  padded = dir//'/fd.deck'
  if (osao_initialize(ctx, deck_file=padded) /= OSAO_OK) then
    line = osao_last_error()
    call fail('osao_initialize from a blank-padded file name: '//line(1:100))
    if (osao_initialize(ctx, deck_file=trim(padded)) /= OSAO_OK) &
      call fail('osao_initialize: '//osao_last_error())
  end if
  if (c_associated(ctx%ptr)) then
    name = 'temp'
    if (osao_set_value(ctx, name, 2.5d0) /= OSAO_OK) call fail('osao_set_value, padded name')
    if (osao_execute(ctx, 0, 0d0, x, types=types, box=box) /= OSAO_OK) &
      call fail('osao_execute: '//osao_last_error(ctx))
    if (osao_finalize(ctx) /= OSAO_OK) call fail('osao_finalize')
    ! The label does not fit 32 x 32 pixels: the log quotes it, with the value set.
    open (newunit=k, file=dir//'/fd.log', status='old', action='read')
    found = .false.
    do
      read (k, '(a)', iostat=i) line
      if (i /= 0) exit
      if (index(line, 'the label "2.5"') > 0) found = .true.
    end do
    close (k)
    if (.not. found) call fail('the label does not show the value set under a padded name')
  end if
  if (failed /= 0) stop 1
  print '(a)', 'all checks passed'

contains
  subroutine fail(what)
    character(len=*), intent(in) :: what
    print '(a)', 'FAIL '//what
    failed = 1
  end subroutine fail
end program test_module
