! osao for Fortran simulation codes: ISO_C_BINDING interfaces to the C API in osao.h, and
! wrappers that take Fortran strings and x(3,n) position arrays. The queries of osao_query.h are
! in the module osao_query (osao_query.f90).
!
!   use osao
!   type(osao_context) :: ctx
!   if (osao_initialize(ctx, deck_file='render.deck', comm=MPI_COMM_WORLD) /= OSAO_OK) &
!     print *, osao_last_error()
!   (comm is an INTEGER handle: with `use mpi_f08` pass MPI_COMM_WORLD%MPI_VAL)
!   each step: status = osao_execute(ctx, step, time, x, types=itype, box=box)
!   (with bonds: ..., bonds=pairs) where pairs(2, nbonds) holds 1-based particle indices
!   at the end: status = osao_finalize(ctx)
!
! Arrays given to osao_particles_xyz / osao_execute must have the TARGET attribute (or be
! pointers): osao keeps their addresses until the execute call returns, never longer.
module osao
  use, intrinsic :: iso_c_binding
  implicit none
  private

  ! Status values (enum osao_status).
  integer(c_int), parameter, public :: OSAO_OK = 0              ! done
  integer(c_int), parameter, public :: OSAO_SKIPPED = 1         ! not a step the deck renders
  integer(c_int), parameter, public :: OSAO_ERROR_DECK = 2      ! the deck is wrong
  integer(c_int), parameter, public :: OSAO_ERROR_ARGUMENT = 3  ! bad pointer, particles, box, step
  integer(c_int), parameter, public :: OSAO_ERROR_GL = 4        ! no EGL / OpenGL 4.5, GL failure
  integer(c_int), parameter, public :: OSAO_ERROR_IO = 5        ! an output cannot be written
  integer(c_int), parameter, public :: OSAO_ERROR_MPI = 6       ! an MPI call failed
  integer(c_int), parameter, public :: OSAO_ERROR_INTERNAL = 7  ! a bug in osao
  ! Element types (enum osao_real).
  integer(c_int), parameter, public :: OSAO_FLOAT64 = 0  ! real(c_double)
  integer(c_int), parameter, public :: OSAO_FLOAT32 = 1  ! real(c_float)
  ! Pass as comm when the code does not use MPI.
  integer(c_int), parameter, public :: OSAO_NO_MPI = -1

  ! struct osao_particles, field for field (strides in bytes; unused arrays c_null_ptr).
  type, bind(c), public :: osao_particles
    integer(c_size_t) :: count = 0                  ! particles on this rank
    integer(c_int) :: real = OSAO_FLOAT64           ! element type of x, y, z, radius, scalar
    type(c_ptr) :: x = c_null_ptr                   ! first x coordinate
    type(c_ptr) :: y = c_null_ptr                   ! first y coordinate
    type(c_ptr) :: z = c_null_ptr                   ! first z coordinate
    integer(c_size_t) :: position_stride = 0        ! bytes between particles' coordinates
    type(c_ptr) :: type = c_null_ptr                ! int32 1-based types; null: all type 1
    integer(c_size_t) :: type_stride = 0            ! bytes between types
    type(c_ptr) :: radius = c_null_ptr              ! per-particle radii; null: deck `radius`
    integer(c_size_t) :: radius_stride = 0          ! bytes between radii
    type(c_ptr) :: scalar = c_null_ptr              ! values for `color_by scalar`
    integer(c_size_t) :: scalar_stride = 0          ! bytes between scalars
    type(c_ptr) :: mask = c_null_ptr                ! uint8, non-zero: draw; null: draw all
    integer(c_size_t) :: mask_stride = 0            ! bytes between mask bytes
    type(c_ptr) :: shape = c_null_ptr               ! 3 semi-axes each (0 0 0: sphere); null: none
    integer(c_size_t) :: shape_stride = 0           ! bytes between particles' shapes
    type(c_ptr) :: orientation = c_null_ptr         ! unit quaternions w x y z; null: identity
    integer(c_size_t) :: orientation_stride = 0     ! bytes between quaternions
  end type osao_particles

  ! struct osao_bonds: pairs of 0-based particle indices (osao_execute's `bonds` takes 1-based
  ! ones and fills this).
  type, bind(c), public :: osao_bonds
    integer(c_size_t) :: count = 0                  ! bonds
    integer(c_size_t) :: ghost_count = 0            ! other ranks' atoms after the own ones
    type(c_ptr) :: atoms = c_null_ptr               ! int32 pairs
    integer(c_size_t) :: stride = 8                 ! bytes between pairs
    type(c_ptr) :: type = c_null_ptr                ! int32 bond types; null: all type 1
    integer(c_size_t) :: type_stride = 4            ! bytes between types
  end type osao_bonds

  ! struct osao_box: an orthogonal box, or a triclinic cell (lo, hi as LAMMPS boxlo, boxhi).
  type, bind(c), public :: osao_box
    real(c_double) :: lo(3) = 0                     ! lower corner
    real(c_double) :: hi(3) = 0                     ! upper corner
    integer(c_int) :: periodic(3) = 1               ! non-zero on periodic axes
    real(c_double) :: tilt(3) = 0                   ! xy, xz, yz; 0 for an orthogonal box
  end type osao_box

  ! A progress-line callback: subroutine cb(line, user_data) bind(c), both type(c_ptr), value;
  ! osao_c_string(line) gives the line as a Fortran string.
  abstract interface
    subroutine osao_log_callback(line, user_data) bind(c)
      import :: c_ptr
      type(c_ptr), value :: line                    ! the line, NUL-terminated
      type(c_ptr), value :: user_data               ! as given to osao_set_log_callback
    end subroutine osao_log_callback
  end interface
  public :: osao_log_callback

  ! An osao session (osao_context*); c_null_ptr until osao_initialize succeeds.
  type, public :: osao_context
    type(c_ptr) :: ptr = c_null_ptr                 ! the C handle
  end type osao_context

  ! The C functions themselves, for callers that build their own arguments.
  interface
    ! osao_initialize(deck_file, deck_text, fortran_comm, &context)
    function osao_initialize_c(deck_file, deck_text, fortran_comm, context) &
        bind(c, name='osao_initialize') result(status)
      import :: c_ptr, c_int
      type(c_ptr), value :: deck_file               ! NUL-terminated path or c_null_ptr
      type(c_ptr), value :: deck_text               ! NUL-terminated deck text or c_null_ptr
      integer(c_int), value :: fortran_comm         ! the MPI communicator handle or OSAO_NO_MPI
      type(c_ptr), intent(out) :: context           ! receives the context (null on failure)
      integer(c_int) :: status
    end function osao_initialize_c

    ! osao_execute(context, step, time, &particles, box)
    function osao_execute_c(context, step, time, particles, box) &
        bind(c, name='osao_execute') result(status)
      import :: c_ptr, c_int, c_int64_t, c_double, osao_particles
      type(c_ptr), value :: context                 ! from osao_initialize
      integer(c_int64_t), value :: step             ! the time step number
      real(c_double), value :: time                 ! the simulated time
      type(osao_particles), intent(in) :: particles ! this rank's particles
      type(c_ptr), value :: box                     ! c_loc of an osao_box, or c_null_ptr
      integer(c_int) :: status
    end function osao_execute_c

    ! osao_execute_bonded(context, step, time, &particles, bonds, box)
    function osao_execute_bonded_c(context, step, time, particles, bonds, box) &
        bind(c, name='osao_execute_bonded') result(status)
      import :: c_ptr, c_int, c_int64_t, c_double, osao_particles
      type(c_ptr), value :: context                 ! from osao_initialize
      integer(c_int64_t), value :: step             ! the time step number
      real(c_double), value :: time                 ! the simulated time
      type(osao_particles), intent(in) :: particles ! this rank's particles
      type(c_ptr), value :: bonds                   ! c_loc of an osao_bonds, or c_null_ptr
      type(c_ptr), value :: box                     ! c_loc of an osao_box, or c_null_ptr
      integer(c_int) :: status
    end function osao_execute_bonded_c

    ! osao_execute_refused(context, step, why): the wrappers' refusal of an argument, under
    ! on_error and agreed on every rank
    function osao_execute_refused_c(context, step, why) &
        bind(c, name='osao_execute_refused') result(status)
      import :: c_ptr, c_int, c_int64_t, c_char
      type(c_ptr), value :: context                 ! from osao_initialize
      integer(c_int64_t), value :: step             ! the time step number
      character(kind=c_char), intent(in) :: why(*)  ! NUL-terminated
      integer(c_int) :: status
    end function osao_execute_refused_c

    ! osao_set_opacity(context, opacity, stride), for callers of osao_execute_c and
    ! osao_execute_bonded_c: the osao_execute wrappers set it on each call (their `opacity`)
    function osao_set_opacity_c(context, opacity, stride) &
        bind(c, name='osao_set_opacity') result(status)
      import :: c_ptr, c_int, c_size_t
      type(c_ptr), value :: context                 ! from osao_initialize
      type(c_ptr), value :: opacity                 ! c_loc of real(c_float) per particle, or null
      integer(c_size_t), value :: stride            ! bytes from one to the next (4)
      integer(c_int) :: status
    end function osao_set_opacity_c

    ! osao_set_value(context, name, value)
    function osao_set_value_c(context, name, value) bind(c, name='osao_set_value') result(status)
      import :: c_ptr, c_int, c_double
      type(c_ptr), value :: context                 ! from osao_initialize
      type(c_ptr), value :: name                    ! NUL-terminated NAME of {v_NAME}
      real(c_double), value :: value                ! its value for the frames that follow
      integer(c_int) :: status
    end function osao_set_value_c

    ! osao_flush(context)
    function osao_flush_c(context) bind(c, name='osao_flush') result(status)
      import :: c_ptr, c_int
      type(c_ptr), value :: context                 ! may be c_null_ptr
      integer(c_int) :: status
    end function osao_flush_c

    ! osao_finalize(context)
    function osao_finalize_c(context) bind(c, name='osao_finalize') result(status)
      import :: c_ptr, c_int
      type(c_ptr), value :: context                 ! may be c_null_ptr
      integer(c_int) :: status
    end function osao_finalize_c

    ! osao_last_error(context): a C string owned by osao
    function osao_last_error_c(context) bind(c, name='osao_last_error') result(message)
      import :: c_ptr
      type(c_ptr), value :: context                 ! c_null_ptr: the last failed initialize
      type(c_ptr) :: message
    end function osao_last_error_c

    ! osao_set_log_callback(context, callback, user_data)
    function osao_set_log_callback_c(context, callback, user_data) &
        bind(c, name='osao_set_log_callback') result(status)
      import :: c_ptr, c_funptr, c_int
      type(c_ptr), value :: context                 ! from osao_initialize
      type(c_funptr), value :: callback             ! c_funloc of an osao_log_callback, or null
      type(c_ptr), value :: user_data               ! handed to every call
      integer(c_int) :: status
    end function osao_set_log_callback_c

    ! strlen from the C library, to measure osao_last_error's string
    function c_strlen(s) bind(c, name='strlen') result(n)
      import :: c_ptr, c_size_t
      type(c_ptr), value :: s
      integer(c_size_t) :: n
    end function c_strlen
  end interface
  public :: osao_initialize_c, osao_execute_c, osao_execute_bonded_c, osao_finalize_c
  public :: osao_last_error_c
  public :: osao_set_log_callback_c, osao_flush_c, osao_set_opacity_c, osao_set_value_c

  ! osao_execute with an osao_particles or an x(3,n) array, and a default or 64-bit step.
  interface osao_execute
    module procedure execute_particles_i8, execute_particles_i4, execute_xyz_i8, execute_xyz_i4
  end interface osao_execute

  public :: osao_initialize, osao_execute, osao_finalize, osao_last_error
  public :: osao_particles_xyz, osao_make_box, osao_status_name
  public :: osao_set_log_callback, osao_c_string, osao_flush, osao_set_value

contains

  ! A Fortran string as a NUL-terminated C char array.
  pure function c_string(s) result(c)
    character(len=*), intent(in) :: s
    character(kind=c_char) :: c(len(s) + 1)
    integer :: i
    do i = 1, len(s)
      c(i) = s(i:i)
    end do
    c(len(s) + 1) = c_null_char
  end function c_string

  ! Reads a deck file (deck_file, its trailing blanks not part of the name) or deck text
  ! (deck_text; lines split by new_line('a')).
  ! comm: the MPI communicator (INTEGER handle), default OSAO_NO_MPI. Collective.
  function osao_initialize(context, deck_file, deck_text, comm) result(status)
    type(osao_context), intent(out) :: context     ! the new session
    character(len=*), intent(in), optional :: deck_file  ! path of the deck
    character(len=*), intent(in), optional :: deck_text  ! the deck itself
    integer, intent(in), optional :: comm          ! MPI communicator, or OSAO_NO_MPI
    integer(c_int) :: status
    character(kind=c_char), allocatable, target :: file_c(:), text_c(:)
    type(c_ptr) :: file_p, text_p
    integer(c_int) :: fcomm
    file_p = c_null_ptr
    text_p = c_null_ptr
    fcomm = OSAO_NO_MPI
    if (present(deck_file)) then
      ! Trailing blanks are a fixed-length variable's padding (character(len=256) :: deck),
      ! not the file's name.
      allocate (file_c(len_trim(deck_file) + 1))
      file_c = c_string(trim(deck_file))
      file_p = c_loc(file_c)
    end if
    if (present(deck_text)) then
      allocate (text_c(len(deck_text) + 1))
      text_c = c_string(deck_text)
      text_p = c_loc(text_c)
    end if
    if (present(comm)) fcomm = int(comm, c_int)
    status = osao_initialize_c(file_p, text_p, fcomm, context%ptr)
  end function osao_initialize

  ! Describes x(3,n) positions (and optional per-particle arrays) in place: no copy.
  ! The arrays must be TARGETs that live until the osao_execute call that uses them returns.
  ! Sections work (their strides are measured); a wrong shape or a reversed section leaves x
  ! null, so that osao_execute refuses the description with OSAO_ERROR_ARGUMENT.
  function osao_particles_xyz(x, types, radius, scalar, mask) result(p)
    real(c_double), intent(in), target :: x(:, :)                 ! x(1:3, i): particle i
    integer(c_int32_t), intent(in), target, optional :: types(:)  ! 1-based atom types
    real(c_double), intent(in), target, optional :: radius(:)     ! per-particle radii
    real(c_double), intent(in), target, optional :: scalar(:)     ! `color_by scalar` values
    integer(c_int8_t), intent(in), target, optional :: mask(:)    ! non-zero: draw
    type(osao_particles) :: p
    integer :: n
    logical :: ok
    n = size(x, 2)
    p%real = OSAO_FLOAT64
    p%count = int(n, c_size_t)
    if (n == 0) return                             ! no particles on this rank
    ok = size(x, 1) == 3
    if (ok) then
      p%position_stride = byte_stride(c_loc(x(1, 1)), c_loc(x(1, min(2, n))), 24, ok)
    end if
    if (present(types)) then
      ok = ok .and. size(types) >= n
      if (ok) then
        p%type = c_loc(types(1))
        p%type_stride = byte_stride(c_loc(types(1)), c_loc(types(min(2, n))), 4, ok)
      end if
    end if
    if (present(radius)) then
      ok = ok .and. size(radius) >= n
      if (ok) then
        p%radius = c_loc(radius(1))
        p%radius_stride = byte_stride(c_loc(radius(1)), c_loc(radius(min(2, n))), 8, ok)
      end if
    end if
    if (present(scalar)) then
      ok = ok .and. size(scalar) >= n
      if (ok) then
        p%scalar = c_loc(scalar(1))
        p%scalar_stride = byte_stride(c_loc(scalar(1)), c_loc(scalar(min(2, n))), 8, ok)
      end if
    end if
    if (present(mask)) then
      ok = ok .and. size(mask) >= n
      if (ok) then
        p%mask = c_loc(mask(1))
        p%mask_stride = byte_stride(c_loc(mask(1)), c_loc(mask(min(2, n))), 1, ok)
      end if
    end if
    if (ok) then                                   ! AoS: y and z follow x in each column
      p%x = c_loc(x(1, 1))
      p%y = c_loc(x(2, 1))
      p%z = c_loc(x(3, 1))
    end if
  end function osao_particles_xyz

  ! Bytes from one element to the next (packed arrays: `packed`; sections: their stride).
  function byte_stride(first, second, packed, ok) result(stride)
    type(c_ptr), intent(in) :: first, second       ! elements 1 and 2 (the same if only one)
    integer, intent(in) :: packed                  ! the stride of a contiguous array
    logical, intent(inout) :: ok                   ! becomes .false. for a reversed section
    integer(c_size_t) :: stride
    integer(c_intptr_t) :: a, b
    a = transfer(first, a)
    b = transfer(second, b)
    stride = int(packed, c_size_t)                 ! one element: any stride reads it
    if (b > a) stride = int(b - a, c_size_t)
    if (b < a) ok = .false.
  end function byte_stride

  ! A box from its corners; periodic: per axis, default .true. on every axis.
  function osao_make_box(lo, hi, periodic) result(box)
    real(c_double), intent(in) :: lo(3), hi(3)     ! lower and upper corners
    logical, intent(in), optional :: periodic(3)   ! periodic axes
    type(osao_box) :: box
    box%lo = lo
    box%hi = hi
    box%periodic = 1
    if (present(periodic)) box%periodic = merge(1_c_int, 0_c_int, periodic)
  end function osao_make_box

  ! Renders `step` if the deck asks for it; OSAO_SKIPPED otherwise. Collective on rendered steps.
  ! bonds(2, n): 1-based particle indices of each bond (drawn as the deck's `bond` says), with
  ! optional bond_types(n); they are copied to osao_bonds' 0-based pairs for the call.
  ! opacity(n): per particle, 0 (not drawn) to 1 (opaque), negative: the type's (`opacity`).
  ! An opacity shorter than the particles, bond_types shorter than the bonds, or bonds not
  ! shaped (2, n) (a transposed bonds(n, 2)), and, given as x(3, n), an x of another shape,
  ! types shorter than x or either a reversed section, are bad arguments, as osao's own: the
  ! frame is dropped under `on_error` (warn: OSAO_OK, osao_last_error(context) and the error
  ! callback say why; abort: OSAO_ERROR_ARGUMENT), on every rank alike.
  function execute_particles_i8(context, step, time, particles, box, bonds, bond_types, opacity) &
      result(status)
    type(osao_context), intent(in) :: context
    integer(c_int64_t), intent(in) :: step
    real(c_double), intent(in) :: time
    type(osao_particles), intent(in) :: particles
    type(osao_box), intent(in), target, optional :: box  ! absent: the particles frame the image
    integer(c_int32_t), intent(in), optional :: bonds(:, :)
    integer(c_int32_t), intent(in), target, optional :: bond_types(:)
    real(c_float), intent(in), target, contiguous, optional :: opacity(:)
    integer(c_int) :: status
    integer(c_int32_t), allocatable, target :: pairs(:, :), btypes(:)
    type(osao_bonds), target :: b
    type(c_ptr) :: box_ptr, bonds_ptr
    box_ptr = c_null_ptr
    if (present(box)) box_ptr = c_loc(box)
    bonds_ptr = c_null_ptr
    if (present(bonds)) then
      if (size(bonds, 1) /= 2 .and. size(bonds) > 0) then
        ! Read as pairs, bonds(n, 2) would join other particles than it names.
        status = refuse(context, step, 'bonds is bonds('//decimal(size(bonds, 1, c_int64_t))// &
                        ', '//decimal(size(bonds, 2, c_int64_t))//'): it must be bonds(2, '// &
                        'nbonds), the two 1-based particle indices of each bond in a column')
        return
      end if
      pairs = bonds - 1_c_int32_t
      b%count = size(bonds, 2, kind=c_size_t)
      if (b%count > 0) b%atoms = c_loc(pairs)
      if (present(bond_types)) then
        ! Shorter than the bonds: osao would read past its end.
        if (size(bond_types) < size(bonds, 2)) then
          status = refuse(context, step, 'bond_types has '// &
                          decimal(size(bond_types, kind=c_int64_t))//' values for '// &
                          decimal(size(bonds, 2, c_int64_t))// &
                          ' bonds: give one per bond (or leave bond_types out)')
          return
        end if
        btypes = bond_types                        ! contiguous, also from a strided section
        if (size(btypes) > 0) b%type = c_loc(btypes)
      end if
      bonds_ptr = c_loc(b)
    end if
    status = osao_set_opacity_c(context%ptr, c_null_ptr, 4_c_size_t)
    if (present(opacity)) then
      ! Shorter than the particles: osao would read past its end.
      if (size(opacity, kind=c_size_t) < particles%count) then
        status = refuse(context, step, 'opacity has '//decimal(size(opacity, kind=c_int64_t))// &
                        ' values for '//decimal(int(particles%count, c_int64_t))// &
                        ' particles: give one per particle (or leave opacity out)')
        return
      end if
      if (size(opacity) > 0) status = osao_set_opacity_c(context%ptr, c_loc(opacity), 4_c_size_t)
    end if
    status = osao_execute_bonded_c(context%ptr, step, time, particles, bonds_ptr, box_ptr)
  end function execute_particles_i8

  ! The call refused for `what`, as osao refuses a bad argument: under `on_error`, through the
  ! error callback, agreed on every rank (osao_execute_refused).
  function refuse(context, step, what) result(status)
    type(osao_context), intent(in) :: context
    integer(c_int64_t), intent(in) :: step
    character(len=*), intent(in) :: what
    integer(c_int) :: status
    status = osao_execute_refused_c(context%ptr, step, 'osao_execute: '//what//c_null_char)
  end function refuse

  ! An integer in decimal, without blanks.
  function decimal(n) result(s)
    integer(c_int64_t), intent(in) :: n
    character(len=:), allocatable :: s
    character(len=24) :: buffer
    write (buffer, '(i0)') n
    s = trim(buffer)
  end function decimal

  ! The same with a default-integer step.
  function execute_particles_i4(context, step, time, particles, box, bonds, bond_types, opacity) &
      result(status)
    type(osao_context), intent(in) :: context
    integer, intent(in) :: step
    real(c_double), intent(in) :: time
    type(osao_particles), intent(in) :: particles
    type(osao_box), intent(in), target, optional :: box
    integer(c_int32_t), intent(in), optional :: bonds(:, :)
    integer(c_int32_t), intent(in), target, optional :: bond_types(:)
    real(c_float), intent(in), target, contiguous, optional :: opacity(:)
    integer(c_int) :: status
    status = execute_particles_i8(context, int(step, c_int64_t), time, particles, box, bonds, &
                                  bond_types, opacity)
  end function execute_particles_i4

  ! Renders x(3,n) positions (with optional types) if the deck asks for this step.
  function execute_xyz_i8(context, step, time, x, types, box, bonds, bond_types, opacity) result(status)
    type(osao_context), intent(in) :: context
    integer(c_int64_t), intent(in) :: step
    real(c_double), intent(in) :: time
    real(c_double), intent(in), target :: x(:, :)
    integer(c_int32_t), intent(in), target, optional :: types(:)
    type(osao_box), intent(in), target, optional :: box
    integer(c_int32_t), intent(in), optional :: bonds(:, :)
    integer(c_int32_t), intent(in), target, optional :: bond_types(:)
    real(c_float), intent(in), target, contiguous, optional :: opacity(:)
    integer(c_int) :: status
    character(len=:), allocatable :: why
    why = xyz_refusal(x, types)
    if (len(why) > 0) then
      status = refuse(context, step, why)
      return
    end if
    status = execute_particles_i8(context, step, time, osao_particles_xyz(x, types), box, bonds, &
                                  bond_types, opacity)
  end function execute_xyz_i8

  ! Why x(3, n) and types(n) cannot be described ('' if they can): osao_particles_xyz leaves x
  ! null for them, which osao could only call NULL positions.
  function xyz_refusal(x, types) result(why)
    real(c_double), intent(in), target :: x(:, :)
    integer(c_int32_t), intent(in), target, optional :: types(:)
    character(len=:), allocatable :: why
    integer :: n
    n = size(x, 2)
    why = ''
    if (n == 0) return
    if (size(x, 1) /= 3) then
      why = 'x is x('//decimal(size(x, 1, c_int64_t))//', '//decimal(size(x, 2, c_int64_t))// &
            '): it must be x(3, n), the three coordinates of each particle in a column'
    else if (present(types)) then
      if (size(types) < n) why = 'types has '//decimal(size(types, kind=c_int64_t))// &
                                 ' values for '//decimal(int(n, c_int64_t))// &
                                 ' particles: give one per particle (or leave types out)'
    end if
    if (len(why) > 0) return
    if (n > 1) then
      if (transfer(c_loc(x(1, 2)), 0_c_intptr_t) < transfer(c_loc(x(1, 1)), 0_c_intptr_t)) &
        why = 'x is a reversed section (x(:, n:1:-1)): osao reads the particles in increasing '// &
              'order; pass x(:, 1:n), or a copy'
      if (present(types)) then
        if (transfer(c_loc(types(2)), 0_c_intptr_t) < transfer(c_loc(types(1)), 0_c_intptr_t)) &
          why = 'types is a reversed section (types(n:1:-1)): osao reads the particles in '// &
                'increasing order; pass types(1:n), or a copy'
      end if
    end if
  end function xyz_refusal

  ! The same with a default-integer step.
  function execute_xyz_i4(context, step, time, x, types, box, bonds, bond_types, opacity) result(status)
    type(osao_context), intent(in) :: context
    integer, intent(in) :: step
    real(c_double), intent(in) :: time
    real(c_double), intent(in), target :: x(:, :)
    integer(c_int32_t), intent(in), target, optional :: types(:)
    type(osao_box), intent(in), target, optional :: box
    integer(c_int32_t), intent(in), optional :: bonds(:, :)
    integer(c_int32_t), intent(in), target, optional :: bond_types(:)
    real(c_float), intent(in), target, contiguous, optional :: opacity(:)
    integer(c_int) :: status
    status = execute_xyz_i8(context, int(step, c_int64_t), time, x, types, box, bonds, &
                            bond_types, opacity)
  end function execute_xyz_i4

  ! Waits until every frame handed over is written (the deck's `queue`); their errors as
  ! osao_execute reports them. Collective.
  function osao_flush(context) result(status)
    type(osao_context), intent(in) :: context
    integer(c_int) :: status
    status = osao_flush_c(context%ptr)
  end function osao_flush

  ! Prints the summary and frees the session; context%ptr becomes c_null_ptr. Collective.
  function osao_finalize(context) result(status)
    type(osao_context), intent(inout) :: context
    integer(c_int) :: status
    status = osao_finalize_c(context%ptr)
    context%ptr = c_null_ptr
  end function osao_finalize

  ! The last error's message ("" if none); context absent: the last failed osao_initialize.
  function osao_last_error(context) result(message)
    type(osao_context), intent(in), optional :: context
    character(len=:), allocatable :: message
    if (present(context)) then
      message = osao_c_string(osao_last_error_c(context%ptr))
    else
      message = osao_c_string(osao_last_error_c(c_null_ptr))
    end if
  end function osao_last_error

  ! A NUL-terminated C string as a Fortran string ('' for a null pointer).
  function osao_c_string(cstr) result(s)
    type(c_ptr), intent(in) :: cstr
    character(len=:), allocatable :: s
    character(kind=c_char), pointer :: chars(:)
    integer :: i, n
    if (.not. c_associated(cstr)) then
      s = ''
      return
    end if
    n = int(c_strlen(cstr))
    call c_f_pointer(cstr, chars, [n])
    allocate (character(len=n) :: s)
    do i = 1, n
      s(i:i) = chars(i)
    end do
  end function osao_c_string

  ! The value of {v_NAME} in the deck's labels for the frames that follow (name without v_).
  function osao_set_value(context, name, value) result(status)
    type(osao_context), intent(in) :: context
    character(len=*), intent(in) :: name           ! NAME of {v_NAME}; trailing blanks dropped
    real(c_double), intent(in) :: value
    integer(c_int) :: status
    character(kind=c_char), allocatable, target :: name_c(:)
    allocate (name_c(len_trim(name) + 1))
    name_c = c_string(trim(name))                  ! a fixed-length variable's padding dropped
    status = osao_set_value_c(context%ptr, c_loc(name_c), value)
  end function osao_set_value

  ! Calls `callback` with each progress line on rank 0 (also with `log none`); absent: none.
  function osao_set_log_callback(context, callback, user_data) result(status)
    type(osao_context), intent(in) :: context
    procedure(osao_log_callback), optional :: callback
    type(c_ptr), intent(in), optional :: user_data  ! handed to every call; default null
    integer(c_int) :: status
    type(c_ptr) :: user
    user = c_null_ptr
    if (present(user_data)) user = user_data
    if (present(callback)) then
      status = osao_set_log_callback_c(context%ptr, c_funloc(callback), user)
    else
      status = osao_set_log_callback_c(context%ptr, c_null_funptr, user)
    end if
  end function osao_set_log_callback

  ! The status's name ('OSAO_ERROR_DECK'), for messages.
  function osao_status_name(status) result(name)
    integer(c_int), intent(in) :: status
    character(len=:), allocatable :: name
    select case (status)
    case (OSAO_OK); name = 'OSAO_OK'
    case (OSAO_SKIPPED); name = 'OSAO_SKIPPED'
    case (OSAO_ERROR_DECK); name = 'OSAO_ERROR_DECK'
    case (OSAO_ERROR_ARGUMENT); name = 'OSAO_ERROR_ARGUMENT'
    case (OSAO_ERROR_GL); name = 'OSAO_ERROR_GL'
    case (OSAO_ERROR_IO); name = 'OSAO_ERROR_IO'
    case (OSAO_ERROR_MPI); name = 'OSAO_ERROR_MPI'
    case (OSAO_ERROR_INTERNAL); name = 'OSAO_ERROR_INTERNAL'
    case default; name = 'unknown osao status'
    end select
  end function osao_status_name

end module osao
