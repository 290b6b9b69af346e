! osao_query for Fortran: ISO_C_BINDING interfaces to osao_query.h (the settings as the whole
! deck left them, typed, and what the last frame did), and wrappers that give Fortran strings.
!
!   use osao
!   use osao_query
!   if (osao_setting_every(ctx) /= nevery) ...
!   status = osao_last_report(ctx, report)
module osao_query
  use, intrinsic :: iso_c_binding
  use osao, only: osao_context, osao_c_string
  implicit none
  private

  ! struct osao_frame_report: what the last rendered step did (osao_last_report).
  type, bind(c), public :: osao_frame_report
    integer(c_int64_t) :: step = 0                  ! the step
    integer(c_int) :: status = 0                    ! OSAO_OK: written; else why it was dropped
    integer(c_int) :: dropped = 0                   ! non-zero: the frame was not written
    integer(c_size_t) :: particles = 0              ! drawn, over all ranks (rank 0)
    type(c_ptr) :: file = c_null_ptr                ! rank 0: the image file (osao_c_string)
    integer(c_long_long) :: frames = 0              ! frames written since osao_initialize
    integer(c_long_long) :: failures = 0            ! frames dropped since osao_initialize
    real(c_double) :: seconds = 0                   ! wall time in osao_execute, rendered steps
  end type osao_frame_report

  ! The C functions themselves.
  interface
    ! osao_query.h: the settings as the whole deck left them (C strings owned by osao)
    function osao_setting_output_c(context) bind(c, name='osao_setting_output') result(value)
      import :: c_ptr
      type(c_ptr), value :: context
      type(c_ptr) :: value
    end function osao_setting_output_c
    function osao_setting_log_c(context) bind(c, name='osao_setting_log') result(value)
      import :: c_ptr
      type(c_ptr), value :: context
      type(c_ptr) :: value
    end function osao_setting_log_c
    function osao_setting_color_by_c(context) bind(c, name='osao_setting_color_by') result(value)
      import :: c_ptr
      type(c_ptr), value :: context
      type(c_ptr) :: value
    end function osao_setting_color_by_c
    function osao_setting_notes_c(context) bind(c, name='osao_setting_notes') result(value)
      import :: c_ptr
      type(c_ptr), value :: context
      type(c_ptr) :: value
    end function osao_setting_notes_c
    function osao_setting_every_c(context) bind(c, name='osao_setting_every') result(every)
      import :: c_ptr, c_int64_t
      type(c_ptr), value :: context
      integer(c_int64_t) :: every
    end function osao_setting_every_c
    function osao_setting_view_c(context, theta, phi) bind(c, name='osao_setting_view') &
        result(status)
      import :: c_ptr, c_int, c_double
      type(c_ptr), value :: context
      real(c_double), intent(out) :: theta, phi     ! degrees
      integer(c_int) :: status
    end function osao_setting_view_c
    function osao_setting_ao_periodic_c(context) bind(c, name='osao_setting_ao_periodic') &
        result(yes)
      import :: c_ptr, c_int
      type(c_ptr), value :: context
      integer(c_int) :: yes                         ! non-zero for `ao_periodic yes`
    end function osao_setting_ao_periodic_c
    function osao_setting_type_radius_c(context, atom_type) &
        bind(c, name='osao_setting_type_radius') result(radius)
      import :: c_ptr, c_int, c_double
      type(c_ptr), value :: context
      integer(c_int), value :: atom_type
      real(c_double) :: radius                      ! 0: the deck gives the type none
    end function osao_setting_type_radius_c
    function osao_setting_highest_type_c(context, where) &
        bind(c, name='osao_setting_highest_type') result(highest)
      import :: c_ptr, c_int
      type(c_ptr), value :: context
      type(c_ptr), intent(out) :: where             ! where the deck names it
      integer(c_int) :: highest
    end function osao_setting_highest_type_c

    ! osao_last_report(context, &report)
    function osao_last_report_c(context, report) bind(c, name='osao_last_report') result(status)
      import :: c_ptr, c_int, osao_frame_report
      type(c_ptr), value :: context                 ! from osao_initialize
      type(osao_frame_report), intent(out) :: report
      integer(c_int) :: status
    end function osao_last_report_c
  end interface
  public :: osao_last_report_c
  public :: osao_setting_output_c, osao_setting_log_c, osao_setting_color_by_c
  public :: osao_setting_notes_c, osao_setting_every_c, osao_setting_view_c
  public :: osao_setting_ao_periodic_c, osao_setting_type_radius_c, osao_setting_highest_type_c

  public :: osao_last_report
  public :: osao_setting_output, osao_setting_log, osao_setting_color_by, osao_setting_notes
  public :: osao_setting_every, osao_setting_view, osao_setting_ao_periodic
  public :: osao_setting_type_radius, osao_setting_highest_type

contains

  ! The settings as the whole deck left them (osao_query.h).
  function osao_setting_output(context) result(value)
    type(osao_context), intent(in) :: context
    character(len=:), allocatable :: value
    value = osao_c_string(osao_setting_output_c(context%ptr))
  end function osao_setting_output

  function osao_setting_log(context) result(value)
    type(osao_context), intent(in) :: context
    character(len=:), allocatable :: value
    value = osao_c_string(osao_setting_log_c(context%ptr))
  end function osao_setting_log

  function osao_setting_color_by(context) result(value)
    type(osao_context), intent(in) :: context
    character(len=:), allocatable :: value
    value = osao_c_string(osao_setting_color_by_c(context%ptr))
  end function osao_setting_color_by

  ! How `dump image` keywords were read, a line each.
  function osao_setting_notes(context) result(value)
    type(osao_context), intent(in) :: context
    character(len=:), allocatable :: value
    value = osao_c_string(osao_setting_notes_c(context%ptr))
  end function osao_setting_notes

  function osao_setting_every(context) result(every)
    type(osao_context), intent(in) :: context
    integer(c_int64_t) :: every
    every = osao_setting_every_c(context%ptr)
  end function osao_setting_every

  ! `view THETA PHI` in degrees.
  function osao_setting_view(context, theta, phi) result(status)
    type(osao_context), intent(in) :: context
    real(c_double), intent(out) :: theta, phi
    integer(c_int) :: status
    status = osao_setting_view_c(context%ptr, theta, phi)
  end function osao_setting_view

  function osao_setting_ao_periodic(context) result(yes)
    type(osao_context), intent(in) :: context
    logical :: yes
    yes = osao_setting_ao_periodic_c(context%ptr) /= 0
  end function osao_setting_ao_periodic

  ! The radius the deck gives atom type `type`; 0 if none.
  function osao_setting_type_radius(context, atom_type) result(radius)
    type(osao_context), intent(in) :: context
    integer, intent(in) :: atom_type
    real(c_double) :: radius
    radius = osao_setting_type_radius_c(context%ptr, int(atom_type, c_int))
  end function osao_setting_type_radius

  ! The highest atom type the deck names by number (0 if none); `where` (if given) where it does.
  function osao_setting_highest_type(context, where) result(highest)
    type(osao_context), intent(in) :: context
    character(len=:), allocatable, intent(out), optional :: where
    integer :: highest
    type(c_ptr) :: cstr
    highest = osao_setting_highest_type_c(context%ptr, cstr)
    if (present(where)) where = osao_c_string(cstr)
  end function osao_setting_highest_type

  ! What the last rendered step did; osao_c_string(report%file) gives the file name.
  function osao_last_report(context, report) result(status)
    type(osao_context), intent(in) :: context
    type(osao_frame_report), intent(out) :: report
    integer(c_int) :: status
    status = osao_last_report_c(context%ptr, report)
  end function osao_last_report

end module osao_query
