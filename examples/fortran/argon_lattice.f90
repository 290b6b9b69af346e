! A Fortran simulation code's view of osao: 256 argon atoms on an fcc lattice that breathe a
! little each step, rendered every step for 5 steps into the directory given on the command line.
!
!   argon_lattice OUTPUT_DIR      writes OUTPUT_DIR/argon.000000000.png ... argon.000000004.png
!
! Exits with status 1 (after printing osao's message) if any osao call fails or a frame is missing.
program argon_lattice
  use, intrinsic :: iso_c_binding, only: c_double, c_int, c_int32_t
  use osao
  implicit none

  integer, parameter :: cells = 4                ! fcc unit cells per box edge
  integer, parameter :: natoms = 4*cells**3      ! 256 atoms
  integer, parameter :: nsteps = 5               ! steps 0..4, each one rendered
  real(c_double), parameter :: a0 = 5.26d0       ! argon's fcc lattice constant, Angstrom
  real(c_double), parameter :: basis(3, 4) = reshape([0.0d0, 0.0d0, 0.0d0, 0.5d0, 0.5d0, 0.0d0, &
                                                      0.5d0, 0.0d0, 0.5d0, 0.0d0, 0.5d0, 0.5d0], &
                                                     [3, 4])
  real(c_double), parameter :: dt = 0.002d0      ! time per step, ps

  real(c_double), allocatable, target :: x(:, :)     ! positions, x(1:3, i) as LAMMPS x[i][3]
  real(c_double), allocatable :: x0(:, :)            ! lattice sites
  integer(c_int32_t), allocatable, target :: itype(:) ! 1-based atom types (two for colour)
  type(osao_context) :: ctx
  type(osao_particles) :: particles
  type(osao_box) :: box
  character(len=:), allocatable :: dir, deck, frame
  character(len=4096) :: arg
  integer(c_int) :: status
  integer :: i, j, k, b, n, step, arglen
  logical :: exists

  ! The output directory from the command line.
  if (command_argument_count() < 1) then
    write (*, '(a)') 'usage: argon_lattice OUTPUT_DIR'
    stop 2
  end if
  call get_command_argument(1, arg, arglen)
  if (arglen > len(arg)) then
    write (*, '(a)') 'argon_lattice: the output directory name is too long'
    stop 2
  end if
  dir = trim(arg)

  ! The lattice: four basis atoms per cell; type 2 on the face centres, for colour.
  allocate (x(3, natoms), x0(3, natoms), itype(natoms))
  n = 0
  do k = 0, cells - 1
    do j = 0, cells - 1
      do i = 0, cells - 1
        do b = 1, 4
          n = n + 1
          x0(:, n) = a0*([real(i, c_double), real(j, c_double), real(k, c_double)] + basis(:, b))
          itype(n) = merge(1, 2, b == 1)
        end do
      end do
    end do
  end do
  box = osao_make_box([0.0d0, 0.0d0, 0.0d0], [cells*a0, cells*a0, cells*a0])

  ! The deck as text: one keyword per line.
  deck = 'every 1'//new_line('a')// &
         'output '//dir//'/argon.*.png'//new_line('a')// &
         'size 256 256'//new_line('a')// &
         'radius * 1.5'//new_line('a')
  status = osao_initialize(ctx, deck_text=deck)
  if (status /= OSAO_OK) then
    write (*, '(a)') 'osao_initialize failed ('//osao_status_name(status)//'): '//osao_last_error()
    stop 1
  end if

  ! The "dynamics": every atom oscillates about its site with its own phase.
  do step = 0, nsteps - 1
    do n = 1, natoms
      x(:, n) = x0(:, n) + 0.15d0*sin(0.9d0*step + [0.37d0, 0.61d0, 0.83d0]*n)
    end do
    particles = osao_particles_xyz(x, types=itype)
    status = osao_execute(ctx, step, step*dt, particles, box)
    if (status /= OSAO_OK .and. status /= OSAO_SKIPPED) then
      write (*, '(a,i0,a)') 'osao_execute failed at step ', step, &
        ' ('//osao_status_name(status)//'): '//osao_last_error(ctx)
      status = osao_finalize(ctx)
      stop 1
    end if
  end do

  status = osao_finalize(ctx)
  if (status /= OSAO_OK) then
    write (*, '(a)') 'osao_finalize failed ('//osao_status_name(status)//')'
    stop 1
  end if

  ! Every step was a frame: check that each file is there.
  do step = 0, nsteps - 1
    allocate (character(len=len(dir) + 20) :: frame)
    write (frame, '(a,"/argon.",i9.9,".png")') dir, step
    inquire (file=trim(frame), exist=exists)
    if (.not. exists) then
      write (*, '(a)') 'argon_lattice: missing frame '//trim(frame)
      stop 1
    end if
    write (*, '(a)') 'wrote '//trim(frame)
    deallocate (frame)
  end do
end program argon_lattice
